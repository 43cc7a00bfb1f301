from setuptools import find_packages, setup

package_name = 'lgpf_robot_bridge'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    include_package_data=True,
    package_data={package_name: ['data/*', 'data/**/*']},
    install_requires=['numpy', 'pyyaml'],
    zip_safe=False,
    maintainer='LGPF developers',
    maintainer_email='lgpf@example.com',
    description=open('package.xml').read().split('<description>')[1].split('</description>')[0],
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'bridge_node = lgpf_robot_bridge.bridge_node:main',
            'formation_node = lgpf_robot_bridge.formation_node:main',
            'pose_relay = lgpf_robot_bridge.pose_relay_node:main',
        ],
    },
)
