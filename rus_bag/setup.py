from setuptools import find_packages, setup

package_name = 'rus_bag'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='RUS stack maintainers',
    maintainer_email='maintainers@rus-stack.invalid',
    description='MCAP bags (ROS 2 CDR, rosbag2 layout): library, recorder and player nodes.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'bag_recorder = rus_bag.recorder_node:main',
            'bag_player = rus_bag.player_node:main',
            'rus_bag_info = rus_bag.info:main',
        ],
    },
)
