from glob import glob

from setuptools import find_packages, setup

package_name = 'lgpf_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        # Every node's parameter files (config/ at the workspace root links here), for every launch file.
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.xml')),
    ],
    install_requires=['numpy', 'pyyaml'],
    zip_safe=False,
    maintainer='LGPF developers',
    maintainer_email='lgpf@example.com',
    description=open('package.xml').read().split('<description>')[1].split('</description>')[0],
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'lgpf-up = lgpf_bringup.up:main',
            'lgpf-replay = lgpf_bringup.replay:main',
        ],
    },
)
